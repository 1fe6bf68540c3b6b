within StabilizedPlatform.Components;
model Inertia "Rotating body with one degree of freedom (angle measured in the frame of its flanges)"
  parameter Real J(unit="kg.m2", min=0) = 1 "Moment of inertia about the rotation axis";
  parameter Real phi_start(unit="rad") = 0 "Initial angle";
  parameter Real w_start(unit="rad/s") = 0 "Initial angular velocity";
  Interfaces.Flange_a flange_a "Flange a";
  Interfaces.Flange_b flange_b "Flange b";
  Real phi(unit="rad", start=phi_start) "Angle of the body";
  Real w(unit="rad/s", start=w_start) "Angular velocity of the body";
  Real a(unit="rad/s2") "Angular acceleration of the body";
equation
  phi = flange_a.phi;
  phi = flange_b.phi;
  w = der(phi);
  a = der(w);
  J*a = flange_a.tau + flange_b.tau;
end Inertia;
