within StabilizedPlatform.Sensors;
model RateGyro "Single-axis rate gyro: bias, scale factor and white rate noise (angle random walk)"
  parameter Real b(unit="rad/s") = 0 "Constant bias";
  parameter Real k(unit="1") = 0 "Scale-factor error";
  parameter Real N(unit="rad/(s.Hz0.5)", min=0) = 5.8e-5 "Angle random walk: sqrt of the two-sided PSD of the rate noise (0.2 deg/sqrt(h))";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise input";
  Interfaces.RealInput w(unit="rad/s") "True absolute angular rate about the sensitive axis";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples (held over h_noise)";
  Interfaces.RealOutput w_m(unit="rad/s") "Measured angular rate";
equation
  w_m = (1 + k)*w + b + N/sqrt(h_noise)*n;
end RateGyro;
