within StabilizedPlatform.Sources;
model SignalVoltage "Ideal voltage source driven by a signal (motor drive / power amplifier)"
  extends Interfaces.PartialOnePort;
  Interfaces.RealInput v_in(unit="V") "Commanded voltage p.v - n.v";
equation
  v = v_in;
end SignalVoltage;
