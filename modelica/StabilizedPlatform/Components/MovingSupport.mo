within StabilizedPlatform.Components;
model MovingSupport "Support flange moving with the carrying body: its angle is the body's absolute attitude angle, an input"
  Interfaces.Flange_b flange "Support flange (stator, bearing race, stop, encoder scale); its reaction torque goes into the carrying body";
  Interfaces.RealInput phi_b(unit="rad") "Absolute attitude angle of the carrying body about the flange axis";
equation
  flange.phi = phi_b;
end MovingSupport;
