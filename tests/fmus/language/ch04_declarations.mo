// Specification chapter 4: classes, predefined types and declarations.
package Ch04
  model IntegerBoolean "Integer and Boolean parameters"
    parameter Integer n = 3;
    parameter Boolean fast = true;
    Real x(start = 1, fixed = true);
  equation
    der(x) = if fast then -n * x else -x;
  end IntegerBoolean;

  type Mode = enumeration(slow "k = 1", fast "k = 2");

  model Enumeration "an enumeration parameter"
    parameter Mode m = Mode.fast;
    Real x(start = 1, fixed = true);
  equation
    der(x) = if m == Mode.fast then -2 * x else -x;
  end Enumeration;

  record Gains
    Real a = 1;
    Real b = 2;
  end Gains;

  model RecordParameter "a record parameter with a modifier"
    parameter Gains g(b = 3);
    Real x(start = 1, fixed = true);
  equation
    der(x) = -g.a * g.b * x;
  end RecordParameter;

  model ConstantsAndDependent "constants, dependent parameters, attributes"
    constant Real pi2 = 2 * 3.141592653589793;
    parameter Real f(unit = "Hz", min = 0) = 0.5;
    parameter Real w = pi2 * f;
    Real y(unit = "1", nominal = 1);
  equation
    y = sin(w * time);
  end ConstantsAndDependent;

  model Protected "a protected variable is still computed"
    Real y;
  protected
    Real x(start = 2, fixed = true);
  equation
    der(x) = -x;
    y = 3 * x;
  end Protected;

  model BlockIO "a block with input and output"
    input Real u(start = 0);
    output Real y;
  equation
    y = 2 * u + 1;
  end BlockIO;

  model ParameterEquation "a parameter cannot be given an equation"
    parameter Real k = 1;
    Real x(start = 1, fixed = true);
  equation
    der(x) = -k * x;
    k = 2; // invalid: a parameter cannot be given an equation
  end ParameterEquation;

  model StringBinding "a Real parameter bound to a String"
    parameter Real k = "two"; // invalid: type error
    Real y = k * time;
  end StringBinding;

  model IntegerFromReal "an Integer parameter bound to a Real"
    parameter Integer n = 2.5; // invalid: type error
    Real y = n * time;
  end IntegerFromReal;

  model BooleanFromReal "a Boolean equated to a Real"
    Real x(start = 1, fixed = true);
    Boolean b;
  equation
    der(x) = -x;
    b = x + 1; // invalid: type error
  end BooleanFromReal;

  model InputEquation "an equation for an input"
    input Real u;
    Real y;
  equation
    u = time; // invalid: is an input
    y = 2 * u;
  end InputEquation;

  model DerOfInteger "der() of an Integer"
    parameter Integer n = 1;
    Integer k(start = 0);
    Real y;
  equation
    der(k) = n; // invalid: only a Real has a derivative
    y = k;
  end DerOfInteger;

  model DuplicateDeclaration "the same name declared twice"
    Real x;
    Real x; // invalid: declares 'x' twice
  equation
    x = time;
  end DuplicateDeclaration;

  model UnknownAttribute "Real has no attribute 'speed'"
    Real x(speed = 2); // invalid: unknown attribute
  equation
    x = time;
  end UnknownAttribute;

  model Unbalanced "one equation short" // invalid: unbalanced
    Real x;
    Real y;
  equation
    x = time;
  end Unbalanced;

  model DiscreteReal "a discrete Real, changed only at events"
    discrete Real d(start = 1, fixed = true);
    Real y;
  equation
    y = d * time;
  end DiscreteReal;

  model BooleanVariable "a Boolean variable from a relation, an Integer from the Boolean"
    Boolean late;
    Integer k;
    Real y;
  equation
    late = time > 0.5;
    k = if late then 2 else 1;
    y = k * time;
  end BooleanVariable;

  model DiscreteInputs "Integer and Boolean inputs at their start values (tests/fmus/test_discrete_inputs.py drives them)"
    input Boolean b(start = true);
    input Integer k(start = 2);
    Real x(start = 0, fixed = true);
    output Real y;
    output Integer m;
  equation
    der(x) = if b then k else -k;
    y = if b then x else 10 * x;
    m = 2 * k;
  end DiscreteInputs;

  model DiscreteInputEquation "an equation for a Boolean input: the importer sets it"
    input Boolean b;
    Real x(start = 0, fixed = true);
  equation
    der(x) = 1;
    b = x > 0.5; // invalid: input 'b' is given by an equation
  end DiscreteInputEquation;

  model IntegerVariable "an Integer variable computed from a Real"
    Integer k;
    Real y;
  equation
    k = integer(2.5 * time);
    y = k;
  end IntegerVariable;

  model StringParameter "String parameters read nowhere or in an assert's message: FMI String parameters"
    parameter String name = "pitch" "the axis";
    parameter String unused;
    Real y = 2 * time;
  equation
    assert(y < 10, "y too large on axis " + name);
  end StringParameter;

  model StringInEquation "String parameters compared in equations: decided when the model is compiled"
    parameter String mode = "fast";
    parameter String axis = "pitch";
    constant String slow = "slow";
    Real y;
    Real z;
  equation
    y = if mode == "fast" then 2 * time else time;
    z = if axis <> "roll" and mode <> slow then 3 else 4;
  end StringInEquation;
  model StringValueNeeded "a String parameter whose value an equation needs otherwise"
    parameter String mode = "fast";
    Real y;
  equation
    y = if mode > "a" then 2 * time else time; // unsupported: a String is supported only in assert messages
  end StringValueNeeded;

  model PartialComponent "a component of a partial class"
    partial model Sensor
      output Real y;
    end Sensor;
    Sensor s; // invalid: of the partial class 'Sensor'
  end PartialComponent;

  model ArrayValueTooLong "more values than the declared size"
    parameter Real k[2] = {1, 2, 3}; // invalid: declared with 2 elements and its value lists 3
    Real y = k[1] * time;
  end ArrayValueTooLong;

  model EnumerationArrays "an enumeration as array size, for range, index and Integer()"
    type Axis = enumeration(roll, pitch, yaw);
    parameter Real gain[Axis] = {1, 2, 3};
    Real y[Axis];
    Real s;
    Real p = y[Axis.pitch];
    Integer k = Integer(Axis.yaw);
  equation
    for a in Axis loop
      y[a] = gain[a] * time;
    end for;
    s = sum(y);
  end EnumerationArrays;

  model IntegerOfReal "Integer() converts enumeration values only"
    Real y = Integer(time); // invalid: takes an enumeration value
  end IntegerOfReal;
  model ConstantWithoutValue "a constant must have a value"
    constant Real c; // invalid: has no value
    Real y = c * time;
  end ConstantWithoutValue;

  model PackageComponent "a package is not a class of components"
    package Settings
      constant Real gain = 2;
    end Settings;
    Settings s; // invalid: which is not a class of components
    Real y = Settings.gain * time;
  end PackageComponent;

  package Vectors "array types (specification 4.5.1), used by the cases below"
    constant Integer n = 2;
    type Vec3 = Real[3];
    type Start3 = Real[3](start = {1, 2, 4}, each fixed = true);
    type Pos3 = Vec3(each unit = "m");
    type M23 = Vec3[2];
    type VecN = Real[n];
    type PerMode = Real[Mode];
    type Open = Real[:];
    function total "an open array type as input"
      input Open a;
      output Real s;
    algorithm
      s := sum(a);
    end total;
    function scaled "an array type as input and output"
      input Vec3 a;
      input Real k;
      output Vec3 b;
    algorithm
      b := k * a;
    end scaled;
    record Frame
      Vec3 r;
      Real m = 1;
    end Frame;
  end Vectors;

  model ArrayTypeMotion "components of a local array type, a vector equation between them"
    type Vec3 = Real[3];
    Vec3 x(start = {1, 2, 3}, each fixed = true);
    Vec3 v;
  equation
    v = {1, 2 * time, -x[3]};
    der(x) = v;
  end ArrayTypeMotion;

  model ArrayTypeModifier "a type's modifiers apply to its components, below their own"
    Vectors.Start3 x;
    Vectors.Start3 z(start = {3, 2, 1});
    Vectors.Pos3 p(start = {0, 1, 2}, each fixed = true);
  equation
    der(x) = -x;
    der(z) = -2 * z;
    der(p) = {1, 1, 1};
  end ArrayTypeModifier;

  model ArrayTypeOwnDims "a component's own sizes come before its type's: Vec3 r[2] is Real r[2, 3]"
    Vectors.Vec3 r[2](start = {{1, 2, 3}, {4, 5, 6}}, each fixed = true);
    Vectors.Vec3 e[2](each start = {1, 2, 3}, each fixed = true);
    Vectors.Start3 s[2];
    Vectors.M23 m = {{1, 2, 3}, {4, 5, time}};
  equation
    der(r) = -r;
    der(e) = -2 * e;
    der(s) = -s;
  end ArrayTypeOwnDims;

  model ArrayTypeQualified "types of a package by qualified name, sizes from a package constant, an enumeration"
    Ch04.Vectors.Pos3 p = {time, 2 * time, 3};
    Vectors.VecN w = {time, 2 * time};
    Vectors.PerMode g = {1, time};
    Real y = sum(p) + sum(w) + g[Mode.fast];
  end ArrayTypeQualified;

  model ArrayTypeFunction "a function taking and returning an array type, a record field of one"
    Vectors.Vec3 y = Vectors.scaled({1, 2, time}, 2);
    Vectors.Frame f;
    Real z = f.r[2] * time;
    Real s = Vectors.total({1, 2, time});
  equation
    f.r = Vectors.scaled({1, 2, time}, -1);
  end ArrayTypeFunction;

  model ArrayTypeValueTooShort "a value of fewer elements than the type's size"
    Vectors.Vec3 r = {1, 2}; // invalid: its value lists 2
  end ArrayTypeValueTooShort;

  model ArrayTypeStartTooShort "a start value of fewer elements than the type's size"
    Vectors.Vec3 r(start = {1, 2}, each fixed = true); // invalid: lists 2
  equation
    der(r) = {1, 1, 1};
  end ArrayTypeStartTooShort;

  model ArrayTypeArgumentTooShort "a function argument of fewer elements than the input's type"
    Vectors.Vec3 y = Vectors.scaled({1, 2}, time); // invalid: do not match
  end ArrayTypeArgumentTooShort;

  model ArrayTypeReplaceable "a replaceable array type"
    replaceable type V = Real[2];
    V v = {time, 1}; // unsupported: a replaceable array type
  end ArrayTypeReplaceable;
end Ch04;
