within StabilizedPlatform.Sources;
model DrydenLongitudinal "Dryden shaping filter H_u = sigma*sqrt(2L/(pi V))/(1 + (L/V) s) driven by held unit white noise"
  parameter Real sigma(unit="m/s", min=0) = 1 "Turbulence intensity (standard deviation of the output)";
  parameter Real L(unit="m", min=0) = 300 "Turbulence scale length";
  parameter Real V(unit="m/s", min=0) = 65 "True airspeed";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise input";
  parameter Real T(unit="s") = L/V "Filter time constant";
  parameter Real K(unit="m/s.s0.5") = sigma*sqrt(2*L/(3.14159265358979*V)) "Filter gain";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples held over h_noise";
  Interfaces.RealOutput y(unit="m/s") "Gust velocity";
  Real x(unit="m/s", start=0) "Filter state";
equation
  T*der(x) = -x + K*sqrt(3.14159265358979/h_noise)*n;
  y = x;
end DrydenLongitudinal;
