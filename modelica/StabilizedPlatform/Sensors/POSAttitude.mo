within StabilizedPlatform.Sensors;
model POSAttitude "Position and Orientation System attitude channel: true angle plus white output noise"
  parameter Real sigma(unit="rad", min=0) = 1.3963e-4 "Standard deviation of the output noise per sample (0.008 deg)";
  parameter Real offset(unit="rad") = 0 "Constant attitude error (boresight misalignment)";
  Interfaces.RealInput angle(unit="rad") "True attitude angle";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples";
  Interfaces.RealOutput angle_m(unit="rad") "Measured attitude angle";
equation
  angle_m = angle + offset + sigma*n;
end POSAttitude;
