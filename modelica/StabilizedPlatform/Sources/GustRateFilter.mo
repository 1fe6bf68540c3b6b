within StabilizedPlatform.Sources;
model GustRateFilter "Gust pitch/yaw rate from a gust velocity (MIL-F-8785C): y = s_gn*(s/V)/(1 + T s)*u"
  parameter Real V(unit="m/s", min=0) = 65 "True airspeed";
  parameter Real T(unit="s", min=0) = 0.311 "Filter time constant (4b/(pi V) for q_g, 3b/(pi V) for r_g)";
  parameter Real s_gn(unit="1") = 1 "Sign: +1 for q_g from w_g, -1 for r_g from v_g";
  Interfaces.RealInput u(unit="m/s") "Gust velocity (w_g or v_g)";
  Interfaces.RealOutput y(unit="rad/s") "Gust angular rate (q_g or r_g)";
  Real x(unit="m/s", start=0) "Filter state (low-passed gust velocity)";
equation
  T*der(x) = u - x;
  y = s_gn*(u - x)/(T*V);
end GustRateFilter;
