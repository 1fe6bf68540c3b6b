within StabilizedPlatform.Interfaces;
connector NegativePin "Electrical pin (negative)"
  Real v(unit="V") "Potential at the pin";
  flow Real i(unit="A") "Current flowing into the pin";
end NegativePin;
