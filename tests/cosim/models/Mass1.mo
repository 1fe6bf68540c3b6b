model Mass1 "Mass on a wall spring-damper, pushed by a coupling force"
  parameter Real m1(unit="kg") = 1.0 "Mass";
  parameter Real k1(unit="N/m") = 10.0 "Wall spring stiffness";
  parameter Real d1(unit="N.s/m") = 0.2 "Wall damper";
  input Real F(unit="N") "Coupling force on the mass";
  output Real x1(unit="m") "Position";
  output Real v1(unit="m/s") "Velocity";
  Real x(unit="m", start=0.1, fixed=true) "Position state";
  Real v(unit="m/s", start=0.0, fixed=true) "Velocity state";
equation
  der(x) = v;
  m1*der(v) = -k1*x - d1*v + F;
  x1 = x;
  v1 = v;
  annotation(experiment(StartTime=0, StopTime=2, Interval=0.01));
end Mass1;
