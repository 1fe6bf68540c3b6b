// Legal (two different attributes of x), but the parser files modifications by name and would drop start.
model AttributesApart "two attributes of one element modified in two arguments"
  model State
    Real x;
  equation
    der(x) = -x;
  end State;
  State s(x(start = 2), x(fixed = true)); // unsupported: write its attributes in one 'x(...)'
end AttributesApart;
