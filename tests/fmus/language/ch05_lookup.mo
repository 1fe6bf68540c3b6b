// Specification chapter 5: scoping, name lookup and imports (and 13, packages).
package Ch05
  package Constants
    constant Real g = 9.81;
    package Deep
      constant Real k = 2;
    end Deep;
  end Constants;

  model QualifiedConstant "a constant read through its package path"
    Real y;
  equation
    y = Constants.g * time + Constants.Deep.k;
  end QualifiedConstant;

  model ImportQualified "import A.B;"
    import Ch05.Constants.Deep;
    Real y;
  equation
    y = Deep.k * time;
  end ImportQualified;

  model ImportRenaming "import D = A.B;"
    import C = Ch05.Constants;
    Real y;
  equation
    y = C.g + time;
  end ImportRenaming;

  model ImportWildcard "import A.*;"
    import Ch05.Constants.*;
    Real y;
  equation
    y = g * 2;
  end ImportWildcard;

  model Nested "a nested class used by its short name"
    model Gain
      parameter Real k = 3;
      input Real u;
      output Real y;
    equation
      y = k * u;
    end Gain;
    Gain gain(k = 4);
  equation
    gain.u = time;
  end Nested;

  model InnerOuter "an outer component refers to the inner one"
    model Environment
      parameter Real T = 300;
    end Environment;
    model Probe
      outer Environment env;
      Real y;
    equation
      y = env.T * time;
    end Probe;
    inner Environment env(T = 250);
    Probe probe;
  end InnerOuter;

  model ConditionalComponent "a component that exists only when its condition holds"
    model Source
      output Real y = 5;
    end Source;
    parameter Boolean use = false;
    Source extra if use;
    Real y;
  equation
    y = 2 * time;
  end ConditionalComponent;

  model UnknownClass "a component of a class nobody declared"
    Nowhere.Thing thing; // invalid: Nowhere
  end UnknownClass;

  model UnknownVariable "a reference to a variable nobody declared"
    Real x;
  equation
    x = y + time; // invalid: unknown name 'y'
  end UnknownVariable;

  model UnknownMember "a member a component does not have"
    model Part
      Real v = time;
    end Part;
    Part part;
    Real y;
  equation
    y = part.w; // invalid: 'part.w'
  end UnknownMember;

  encapsulated model Sealed "an encapsulated class sees nothing outside"
    Real y;
  equation
    y = Constants.g; // invalid: 'Constants' is not visible in the encapsulated class
  end Sealed;

  encapsulated model SealedImport "an encapsulated class sees what it imports, its own classes and the predefined"
    import Ch05.Constants;
    model Twice
      input Real u;
      output Real y = 2 * u;
    end Twice;
    Twice twice;
    Real y;
    Real s;
  equation
    twice.u = time;
    y = Constants.g * twice.y + sum({i * time for i in 1:3});
    s = sin(time);
  end SealedImport;

  encapsulated model SealedType "an encapsulated class cannot use a sibling class as a type"
    Nested.Gain gain; // invalid: 'Nested' is not visible in the encapsulated class
  equation
    gain.u = time;
  end SealedType;
  encapsulated model SealedNested "a class nested in an encapsulated one sees what the encapsulated one imports"
    import Ch05.Constants;
    model Inner
      Real y;
    equation
      y = Constants.g * time;
    end Inner;
    Inner part;
  end SealedNested;

  encapsulated model SealedNestedLeak "a class nested in an encapsulated one sees nothing beyond it"
    model Inner
      Real y;
    equation
      y = Constants.g * time; // invalid: 'Constants' is not visible in Ch05.SealedNestedLeak.Inner, nested in the encapsulated class
    end Inner;
    Inner part;
  end SealedNestedLeak;
  model ProtectedFromOutside "a protected element read through a component"
    model Filter
      output Real y = x;
    protected
      Real x = 2 * time;
    end Filter;
    Filter f;
    Real z = f.x; // invalid: 'x' is protected in Filter
  end ProtectedFromOutside;
  model OuterInBinding "bindings that read an outer component, two levels down"
    model World
      parameter Real g = 9.81;
    end World;
    model Body
      outer World world;
      outer Real gain;
      Real f = world.g * gain * time;
    end Body;
    model Assembly
      Body b;
    end Assembly;
    inner World world(g = 10);
    inner Real gain = 3;
    Assembly a;
  end OuterInBinding;
  model OuterInParameter "a parameter bound to an element of an outer component"
    model World
      parameter Real g = 9.81;
    end World;
    model Body
      outer World world;
      parameter Real weight = 2 * world.g;
      Real f = weight * time;
    end Body;
    inner World world;
    Body b;
  end OuterInParameter;
  model OuterNearest "an outer in a parameter binding and a start value: the inner of the nearest enclosing instance"
    model World
      parameter Real g = 9.81;
    end World;
    model Body
      outer World world;
      parameter Real w = 2 * world.g;
      Real x(start = world.g, fixed = true);
    equation
      der(x) = w;
    end Body;
    model Lab
      inner World world(g = 1.62);
      Body b;
    end Lab;
    inner World world;
    Lab lab;
    Body b;
  end OuterNearest;
  model StandardLibraryPart "the part of the Modelica Standard Library fmus ships: types, constants, functions, connectors"
    import SI = Modelica.Units.SI;
    import Modelica.Constants.pi;
    import Modelica.Math.*;
    parameter SI.Inertia J = 0.5;
    parameter Modelica.SIunits.Torque tau = 2;
    parameter Real a_deg = 30;
    SI.Angle phi(start = 0, fixed = true);
    SI.AngularVelocity w(start = 0, fixed = true);
    Real s = sin(Modelica.Units.Conversions.from_deg(a_deg)) + Modelica.Math.atan2(1, 1) * 4 / pi;
    Modelica.Blocks.Interfaces.RealOutput y;
  equation
    der(phi) = w;
    J * der(w) = tau;
    y = cos(phi) + Modelica.Constants.g_n * exp(-time);
  end StandardLibraryPart;
  model StandardLibraryBeyond "a class of the Modelica Standard Library fmus does not ship"
    Modelica.Mechanics.Rotational.Components.Inertia inertia(J = 1); // unsupported: fmus ships only part of the Modelica Standard Library
  end StandardLibraryBeyond;
end Ch05;
