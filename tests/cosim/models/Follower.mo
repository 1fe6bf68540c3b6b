model Follower "x follows the input u through its derivative: der(x) = der(u), so e = x - u stays 0"
  input Real u "Followed signal";
  output Real e "x - u";
  Real x(start=0.0, fixed=true) "Follower";
equation
  der(x) = der(u);
  e = x - u;
  annotation(experiment(StartTime=0, StopTime=1, Interval=0.01));
end Follower;
