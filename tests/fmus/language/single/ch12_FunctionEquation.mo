// Specification chapter 12: a function may not have an equation section.
model FunctionEquation "calls a function whose body is an equation section"
  function twice
    input Real u;
    output Real y;
  equation // invalid: equation section
    y = 2 * u;
  end twice;
  Real y = twice(time);
end FunctionEquation;
