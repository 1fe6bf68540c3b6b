model Failing "y = sqrt(c - x) as an implicit equation: it has no real root once x > c, so the FMU fails"
  parameter Real c = 0.5 "Value of x at which the root disappears";
  output Real y(start=1.0) "Positive root of y*y = c - x";
  Real x(start=0, fixed=true) "Clock state";
equation
  der(x) = 1;
  y*y = c - x;
  annotation(experiment(StartTime=0, StopTime=2, Interval=0.01));
end Failing;
