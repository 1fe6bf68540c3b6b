package Modelica "The part of the Modelica Standard Library that fmus ships: units, constants, elementary functions, signal connectors (written for fmus; the names and meanings are the MSL's)"
  extends Modelica.Icons.Package;

  package Icons "Empty icon classes, for the classes that extend them"
    partial package Package "Icon of a package"
    end Package;
    partial package BasesPackage "Icon of a package of base classes"
    end BasesPackage;
    partial package InterfacesPackage "Icon of a package of interfaces"
    end InterfacesPackage;
    partial package ExamplesPackage "Icon of a package of examples"
    end ExamplesPackage;
    partial package FunctionsPackage "Icon of a package of functions"
    end FunctionsPackage;
    partial package TypesPackage "Icon of a package of types"
    end TypesPackage;
    partial package SourcesPackage "Icon of a package of sources"
    end SourcesPackage;
    partial package SensorsPackage "Icon of a package of sensors"
    end SensorsPackage;
    partial package UtilitiesPackage "Icon of a package of utilities"
    end UtilitiesPackage;
    partial package InternalPackage "Icon of an internal package"
    end InternalPackage;
    partial model Example "Icon of an example"
    end Example;
    partial function Function "Icon of a function"
    end Function;
    partial record Record "Icon of a record"
    end Record;
  end Icons;

  package Constants "Mathematical and physical constants (CODATA 2018; the SI's exact values)"
    extends Modelica.Icons.Package;
    final constant Real pi = 3.141592653589793;
    final constant Real e = 2.718281828459045;
    final constant Real D2R(unit = "rad/deg") = pi / 180 "Degree to radian";
    final constant Real R2D(unit = "deg/rad") = 180 / pi "Radian to degree";
    final constant Real eps = 2.220446049250313e-16 "The difference between 1 and the next double";
    final constant Real small = 1e-60 "A number close to zero";
    final constant Real inf = 1e60 "A number close to infinity";
    final constant Real g_n(unit = "m/s2") = 9.80665 "Standard acceleration of gravity";
    final constant Real G(unit = "m3/(kg.s2)") = 6.67430e-11 "Newtonian constant of gravitation";
    final constant Real c(unit = "m/s") = 299792458 "Speed of light in vacuum";
    final constant Real h(unit = "J.s") = 6.62607015e-34 "Planck constant";
    final constant Real k(unit = "J/K") = 1.380649e-23 "Boltzmann constant";
    final constant Real q(unit = "C") = 1.602176634e-19 "Elementary charge";
    final constant Real N_A(unit = "1/mol") = 6.02214076e23 "Avogadro constant";
    final constant Real R(unit = "J/(mol.K)") = 8.314462618 "Molar gas constant";
    final constant Real F(unit = "C/mol") = 96485.33212 "Faraday constant";
    final constant Real sigma(unit = "W/(m2.K4)") = 5.670374419e-8 "Stefan-Boltzmann constant";
    final constant Real mu_0(unit = "N/A2") = 1.25663706212e-6 "Magnetic constant";
    final constant Real epsilon_0(unit = "F/m") = 8.8541878128e-12 "Electric constant";
    final constant Real T_zero(unit = "K") = -273.15 "Absolute zero in degrees Celsius";
  end Constants;

  package Math "Elementary functions: the built-ins under their MSL names"
    extends Modelica.Icons.Package;
    function sin "Sine"
      input Real u;
      output Real y;
    external "builtin" y = sin(u);
    end sin;
    function cos "Cosine"
      input Real u;
      output Real y;
    external "builtin" y = cos(u);
    end cos;
    function tan "Tangent"
      input Real u;
      output Real y;
    external "builtin" y = tan(u);
    end tan;
    function asin "Inverse sine"
      input Real u;
      output Real y;
    external "builtin" y = asin(u);
    end asin;
    function acos "Inverse cosine"
      input Real u;
      output Real y;
    external "builtin" y = acos(u);
    end acos;
    function atan "Inverse tangent"
      input Real u;
      output Real y;
    external "builtin" y = atan(u);
    end atan;
    function atan2 "Four-quadrant inverse tangent of u1/u2"
      input Real u1;
      input Real u2;
      output Real y;
    external "builtin" y = atan2(u1, u2);
    end atan2;
    function sinh "Hyperbolic sine"
      input Real u;
      output Real y;
    external "builtin" y = sinh(u);
    end sinh;
    function cosh "Hyperbolic cosine"
      input Real u;
      output Real y;
    external "builtin" y = cosh(u);
    end cosh;
    function tanh "Hyperbolic tangent"
      input Real u;
      output Real y;
    external "builtin" y = tanh(u);
    end tanh;
    function exp "Exponential"
      input Real u;
      output Real y;
    external "builtin" y = exp(u);
    end exp;
    function log "Natural logarithm"
      input Real u;
      output Real y;
    external "builtin" y = log(u);
    end log;
    function log10 "Base-10 logarithm"
      input Real u;
      output Real y;
    external "builtin" y = log10(u);
    end log10;
  end Math;

  package Units "Units of the SI and conversions"
    extends Modelica.Icons.Package;
    package SI "Types of the SI's quantities"
      extends Modelica.Icons.Package;
      type Time = Real(final quantity = "Time", final unit = "s");
      type Frequency = Real(final quantity = "Frequency", final unit = "Hz");
      type Length = Real(final quantity = "Length", final unit = "m");
      type Position = Length;
      type Distance = Length(min = 0);
      type Height = Length(min = 0);
      type Diameter = Length(min = 0);
      type Radius = Length(min = 0);
      type Area = Real(final quantity = "Area", final unit = "m2");
      type Volume = Real(final quantity = "Volume", final unit = "m3");
      type Velocity = Real(final quantity = "Velocity", final unit = "m/s");
      type Acceleration = Real(final quantity = "Acceleration", final unit = "m/s2");
      type Angle = Real(final quantity = "Angle", final unit = "rad", displayUnit = "deg");
      type AngularVelocity = Real(final quantity = "AngularVelocity", final unit = "rad/s");
      type AngularAcceleration = Real(final quantity = "AngularAcceleration", final unit = "rad/s2");
      type AngularFrequency = Real(final quantity = "AngularFrequency", final unit = "rad/s");
      type Mass = Real(final quantity = "Mass", final unit = "kg", min = 0);
      type Density = Real(final quantity = "Density", final unit = "kg/m3", min = 0);
      type MomentOfInertia = Real(final quantity = "MomentOfInertia", final unit = "kg.m2");
      type Inertia = MomentOfInertia;
      type Force = Real(final quantity = "Force", final unit = "N");
      type Torque = Real(final quantity = "Torque", final unit = "N.m");
      type Pressure = Real(final quantity = "Pressure", final unit = "Pa");
      type Energy = Real(final quantity = "Energy", final unit = "J");
      type Power = Real(final quantity = "Power", final unit = "W");
      type TranslationalSpringConstant = Real(final quantity = "TranslationalSpringConstant", final unit = "N/m");
      type TranslationalDampingConstant = Real(final quantity = "TranslationalDampingConstant", final unit = "N.s/m");
      type RotationalSpringConstant = Real(final quantity = "RotationalSpringConstant", final unit = "N.m/rad");
      type RotationalDampingConstant = Real(final quantity = "RotationalDampingConstant", final unit = "N.m.s/rad");
      type ThermodynamicTemperature = Real(final quantity = "ThermodynamicTemperature", final unit = "K", min = 0);
      type Temperature = ThermodynamicTemperature;
      type ElectricCurrent = Real(final quantity = "ElectricCurrent", final unit = "A");
      type Current = ElectricCurrent;
      type ElectricPotential = Real(final quantity = "ElectricPotential", final unit = "V");
      type Voltage = ElectricPotential;
      type Resistance = Real(final quantity = "Resistance", final unit = "Ohm");
      type Inductance = Real(final quantity = "Inductance", final unit = "H");
      type Capacitance = Real(final quantity = "Capacitance", final unit = "F");
      type ElectricalTorqueConstant = Real(final quantity = "ElectricalTorqueConstant", final unit = "N.m/A");
      type MagneticFlux = Real(final quantity = "MagneticFlux", final unit = "Wb");
      type PerUnit = Real(unit = "1");
    end SI;
    package NonSI "Units outside the SI"
      extends Modelica.Icons.Package;
      type Angle_deg = Real(final quantity = "Angle", final unit = "deg");
      type AngularVelocity_rpm = Real(final quantity = "AngularVelocity", final unit = "rev/min");
      type Temperature_degC = Real(final quantity = "ThermodynamicTemperature", final unit = "degC");
    end NonSI;
    package Conversions "Conversions to and from units outside the SI"
      extends Modelica.Icons.Package;
      function from_deg "Degree to radian"
        input Real degree;
        output Real radian;
      algorithm
        radian := degree * Modelica.Constants.pi / 180;
      end from_deg;
      function to_deg "Radian to degree"
        input Real radian;
        output Real degree;
      algorithm
        degree := radian * 180 / Modelica.Constants.pi;
      end to_deg;
      function from_rpm "Revolutions per minute to radian per second"
        input Real rpm;
        output Real rs;
      algorithm
        rs := rpm * Modelica.Constants.pi / 30;
      end from_rpm;
      function to_rpm "Radian per second to revolutions per minute"
        input Real rs;
        output Real rpm;
      algorithm
        rpm := rs * 30 / Modelica.Constants.pi;
      end to_rpm;
      function from_degC "Degree Celsius to kelvin"
        input Real Celsius;
        output Real Kelvin;
      algorithm
        Kelvin := Celsius - Modelica.Constants.T_zero;
      end from_degC;
      function to_degC "Kelvin to degree Celsius"
        input Real Kelvin;
        output Real Celsius;
      algorithm
        Celsius := Kelvin + Modelica.Constants.T_zero;
      end to_degC;
    end Conversions;
  end Units;

  package SIunits "The SI types under the names of MSL 3.2"
    extends Modelica.Icons.Package;
    type Time = Modelica.Units.SI.Time;
    type Frequency = Modelica.Units.SI.Frequency;
    type Length = Modelica.Units.SI.Length;
    type Position = Modelica.Units.SI.Position;
    type Distance = Modelica.Units.SI.Distance;
    type Height = Modelica.Units.SI.Height;
    type Diameter = Modelica.Units.SI.Diameter;
    type Radius = Modelica.Units.SI.Radius;
    type Area = Modelica.Units.SI.Area;
    type Volume = Modelica.Units.SI.Volume;
    type Velocity = Modelica.Units.SI.Velocity;
    type Acceleration = Modelica.Units.SI.Acceleration;
    type Angle = Modelica.Units.SI.Angle;
    type AngularVelocity = Modelica.Units.SI.AngularVelocity;
    type AngularAcceleration = Modelica.Units.SI.AngularAcceleration;
    type AngularFrequency = Modelica.Units.SI.AngularFrequency;
    type Mass = Modelica.Units.SI.Mass;
    type Density = Modelica.Units.SI.Density;
    type MomentOfInertia = Modelica.Units.SI.MomentOfInertia;
    type Inertia = Modelica.Units.SI.Inertia;
    type Force = Modelica.Units.SI.Force;
    type Torque = Modelica.Units.SI.Torque;
    type Pressure = Modelica.Units.SI.Pressure;
    type Energy = Modelica.Units.SI.Energy;
    type Power = Modelica.Units.SI.Power;
    type TranslationalSpringConstant = Modelica.Units.SI.TranslationalSpringConstant;
    type TranslationalDampingConstant = Modelica.Units.SI.TranslationalDampingConstant;
    type RotationalSpringConstant = Modelica.Units.SI.RotationalSpringConstant;
    type RotationalDampingConstant = Modelica.Units.SI.RotationalDampingConstant;
    type ThermodynamicTemperature = Modelica.Units.SI.ThermodynamicTemperature;
    type Temperature = Modelica.Units.SI.Temperature;
    type ElectricCurrent = Modelica.Units.SI.ElectricCurrent;
    type Current = Modelica.Units.SI.Current;
    type ElectricPotential = Modelica.Units.SI.ElectricPotential;
    type Voltage = Modelica.Units.SI.Voltage;
    type Resistance = Modelica.Units.SI.Resistance;
    type Inductance = Modelica.Units.SI.Inductance;
    type Capacitance = Modelica.Units.SI.Capacitance;
    type ElectricalTorqueConstant = Modelica.Units.SI.ElectricalTorqueConstant;
    type MagneticFlux = Modelica.Units.SI.MagneticFlux;
    type PerUnit = Modelica.Units.SI.PerUnit;
  end SIunits;

  package Blocks "Signal connectors and partial blocks"
    extends Modelica.Icons.Package;
    package Interfaces "Connectors and partial blocks of signals"
      extends Modelica.Icons.InterfacesPackage;
      connector RealInput = input Real "Real input signal";
      connector RealOutput = output Real "Real output signal";
      connector IntegerInput = input Integer "Integer input signal";
      connector IntegerOutput = output Integer "Integer output signal";
      connector BooleanInput = input Boolean "Boolean input signal";
      connector BooleanOutput = output Boolean "Boolean output signal";
      partial block SO "One output"
        RealOutput y "Output signal";
      end SO;
      partial block SI "One input"
        RealInput u "Input signal";
      end SI;
      partial block SISO "One input, one output"
        RealInput u "Input signal";
        RealOutput y "Output signal";
      end SISO;
      partial block SI2SO "Two inputs, one output"
        RealInput u1 "First input signal";
        RealInput u2 "Second input signal";
        RealOutput y "Output signal";
      end SI2SO;
    end Interfaces;
  end Blocks;
end Modelica;
