// Specification 7.2.4: one modification may not designate the same element twice.
model ModifiedTwice "a parameter given two values in one modification"
  model Gain
    parameter Real k = 1;
    Real y = k * time;
  end Gain;
  Gain g(k = 2, k = 3); // invalid: 'k' is given twice
end ModifiedTwice;
