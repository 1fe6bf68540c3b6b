within StabilizedPlatform.Components;
model Fixed "Flange fixed to the carrying body (angle constant relative to it)"
  parameter Real phi0(unit="rad") = 0 "Fixed angle of the flange";
  Interfaces.Flange_b flange "Fixed flange";
equation
  flange.phi = phi0;
end Fixed;
