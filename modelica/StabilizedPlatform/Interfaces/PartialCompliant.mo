within StabilizedPlatform.Interfaces;
partial model PartialCompliant "Torque element between two flanges, acting on their relative angle"
  extends PartialTwoFlanges;
  Real phi_rel(unit="rad") "Relative angle flange_b.phi - flange_a.phi";
  Real tau(unit="N.m") "Torque into flange_b (and out of flange_a)";
equation
  phi_rel = flange_b.phi - flange_a.phi;
  flange_b.tau = tau;
  flange_a.tau = -tau;
end PartialCompliant;
