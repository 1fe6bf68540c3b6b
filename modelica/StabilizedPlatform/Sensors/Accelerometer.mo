within StabilizedPlatform.Sensors;
model Accelerometer "Three-axis accelerometer on a rotating frame: specific force with lever arm, bias, scale factor, misalignment, noise"
  parameter Real r1(unit="m") = 0 "Sensor position from the rotation centre, frame x";
  parameter Real r2(unit="m") = 0 "Sensor position from the rotation centre, frame y";
  parameter Real r3(unit="m") = 0 "Sensor position from the rotation centre, frame z";
  parameter Real b1(unit="m/s2") = 0 "Constant bias, x";
  parameter Real b2(unit="m/s2") = 0 "Constant bias, y";
  parameter Real b3(unit="m/s2") = 0 "Constant bias, z";
  parameter Real k1(unit="1") = 0 "Scale-factor error, x";
  parameter Real k2(unit="1") = 0 "Scale-factor error, y";
  parameter Real k3(unit="1") = 0 "Scale-factor error, z";
  parameter Real d1(unit="rad") = 0 "Misalignment: small rotation of the sensor axes about frame x";
  parameter Real d2(unit="rad") = 0 "Misalignment: small rotation about frame y";
  parameter Real d3(unit="rad") = 0 "Misalignment: small rotation about frame z";
  parameter Real N(unit="m/(s2.Hz0.5)", min=0) = 9.80665e-4 "White-noise intensity: sqrt of the two-sided PSD (velocity random walk)";
  parameter Real K_b(unit="m/s2/s0.5", min=0) = 5.6e-5 "Bias random-walk intensity (bias std grows as K_b*sqrt(t))";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise inputs (sample-and-hold period)";
  Interfaces.RealInput f_O[3](each unit="m/s2") "Specific force of the rotation centre, frame axes";
  Interfaces.RealInput w[3](each unit="rad/s") "Absolute angular velocity of the frame, frame axes";
  Interfaces.RealInput dw[3](each unit="rad/s2") "Absolute angular acceleration of the frame, frame axes";
  Interfaces.RealInput n[3](each unit="1") "Unit white-noise samples (held over h_noise): measurement noise";
  Interfaces.RealInput n_b[3](each unit="1") "Unit white-noise samples (held over h_noise): bias random walk";
  Interfaces.RealOutput f[3](each unit="m/s2") "Measured specific force, sensor axes";
  Real f_true[3](each unit="m/s2") "True specific force at the sensor location, frame axes";
  Real a_lever[3](each unit="m/s2") "Lever-arm acceleration dw x r + w x (w x r)";
  Real f_mis[3](each unit="m/s2") "True specific force resolved in the misaligned sensor axes";
  Real b_rw[3](each unit="m/s2", each start=0) "Random-walk part of the bias";
  Real wr[3](each unit="m/s") "w x r";
equation
  wr[1] = w[2]*r3 - w[3]*r2;
  wr[2] = w[3]*r1 - w[1]*r3;
  wr[3] = w[1]*r2 - w[2]*r1;
  a_lever[1] = dw[2]*r3 - dw[3]*r2 + w[2]*wr[3] - w[3]*wr[2];
  a_lever[2] = dw[3]*r1 - dw[1]*r3 + w[3]*wr[1] - w[1]*wr[3];
  a_lever[3] = dw[1]*r2 - dw[2]*r1 + w[1]*wr[2] - w[2]*wr[1];
  for i in 1:3 loop
    f_true[i] = f_O[i] + a_lever[i];
    der(b_rw[i]) = K_b/sqrt(h_noise)*n_b[i];
  end for;
  // sensor axes rotated by the small angles d: f_s = f - d x f
  f_mis[1] = f_true[1] - (d2*f_true[3] - d3*f_true[2]);
  f_mis[2] = f_true[2] - (d3*f_true[1] - d1*f_true[3]);
  f_mis[3] = f_true[3] - (d1*f_true[2] - d2*f_true[1]);
  f[1] = (1 + k1)*f_mis[1] + b1 + b_rw[1] + N/sqrt(h_noise)*n[1];
  f[2] = (1 + k2)*f_mis[2] + b2 + b_rw[2] + N/sqrt(h_noise)*n[2];
  f[3] = (1 + k3)*f_mis[3] + b3 + b_rw[3] + N/sqrt(h_noise)*n[3];
end Accelerometer;
