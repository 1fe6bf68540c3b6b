within StabilizedPlatform.Sensors;
model Encoder "Gimbal-axis angle encoder; quantization represented by an equivalent uniform noise input"
  parameter Real q(unit="rad", min=0) = 2.26893e-5 "Angular resolution (RGH41D on the paper's prototype: 0.0013 deg)";
  parameter Real offset(unit="rad") = 0 "Zero offset of the encoder";
  Interfaces.Flange_a flange "Gimbal flange (read head side)";
  Interfaces.Flange_b support "Flange of the carrying body (scale side); the angle measured is flange relative to support";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples; scaled to the quantization noise std q/sqrt(12)";
  Interfaces.RealOutput phi_m(unit="rad") "Measured gimbal angle";
equation
  flange.tau = 0;
  support.tau = 0;
  phi_m = flange.phi - support.phi + offset + q/sqrt(12)*n;
end Encoder;
