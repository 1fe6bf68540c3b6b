model TwoMasses "Mass1 and Mass2Coupling as one model (the monolithic reference)"
  parameter Real m1(unit="kg") = 1.0 "Mass";
  parameter Real k1(unit="N/m") = 10.0 "Wall spring stiffness";
  parameter Real d1(unit="N.s/m") = 0.2 "Wall damper";
  parameter Real m2(unit="kg") = 0.5 "Mass";
  parameter Real k(unit="N/m") = 20.0 "Coupling spring stiffness";
  parameter Real d(unit="N.s/m") = 0.1 "Coupling damper";
  output Real x1(unit="m") "Position of mass 1";
  output Real x2(unit="m") "Position of mass 2";
  output Real F(unit="N") "Coupling force on mass 1";
  Real x(unit="m", start=0.1, fixed=true) "Position state of mass 1";
  Real v(unit="m/s", start=0.0, fixed=true) "Velocity state of mass 1";
  Real y(unit="m", start=0.0, fixed=true) "Position state of mass 2";
  Real w(unit="m/s", start=0.0, fixed=true) "Velocity state of mass 2";
equation
  F = k*(y - x) + d*(w - v);
  der(x) = v;
  m1*der(v) = -k1*x - d1*v + F;
  der(y) = w;
  m2*der(w) = -F;
  x1 = x;
  x2 = y;
  annotation(experiment(StartTime=0, StopTime=2, Interval=0.01));
end TwoMasses;
