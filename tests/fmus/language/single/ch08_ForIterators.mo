// Specification chapter 8: a for-equation with two iterators.
model ForIterators "for i in 1:2, j in 1:3 loop"
  Real b[2, 3];
equation
  for i in 1:2, j in 1:3 loop
    b[i, j] = 10 * i + j + time;
  end for;
end ForIterators;
