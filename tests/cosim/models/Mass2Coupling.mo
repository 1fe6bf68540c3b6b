model Mass2Coupling "Second mass tied to the first by a spring-damper; returns the coupling force"
  parameter Real m2(unit="kg") = 0.5 "Mass";
  parameter Real k(unit="N/m") = 20.0 "Coupling spring stiffness";
  parameter Real d(unit="N.s/m") = 0.1 "Coupling damper";
  input Real x1(unit="m") "Position of the first mass";
  input Real v1(unit="m/s") "Velocity of the first mass";
  output Real F(unit="N") "Force on the first mass";
  Real x2(unit="m", start=0.0, fixed=true) "Position";
  Real v2(unit="m/s", start=0.0, fixed=true) "Velocity";
equation
  F = k*(x2 - x1) + d*(v2 - v1);
  der(x2) = v2;
  m2*der(v2) = -F;
  annotation(experiment(StartTime=0, StopTime=2, Interval=0.01));
end Mass2Coupling;
