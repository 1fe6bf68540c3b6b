within StabilizedPlatform.Components;
model Ground "Electrical ground (zero potential)"
  Interfaces.PositivePin p "Grounded pin";
equation
  p.v = 0;
end Ground;
