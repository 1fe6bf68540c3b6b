within StabilizedPlatform.Interfaces;
partial model PartialOnePort "Electrical two-pin component with one current through it"
  PositivePin p "Positive pin";
  NegativePin n "Negative pin";
  Real v(unit="V") "Voltage p.v - n.v";
  Real i(unit="A") "Current from p through the component to n";
equation
  v = p.v - n.v;
  0 = p.i + n.i;
  i = p.i;
end PartialOnePort;
