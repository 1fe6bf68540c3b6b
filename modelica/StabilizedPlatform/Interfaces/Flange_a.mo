within StabilizedPlatform.Interfaces;
connector Flange_a "Rotational flange (filled): angle and cut torque"
  Real phi(unit="rad") "Angle of the flange";
  flow Real tau(unit="N.m") "Cut torque in the flange (positive into the component)";
end Flange_a;
