within StabilizedPlatform.Interfaces;
connector PositivePin "Electrical pin (positive)"
  Real v(unit="V") "Potential at the pin";
  flow Real i(unit="A") "Current flowing into the pin";
end PositivePin;
