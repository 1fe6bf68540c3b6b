// Specification chapter 7: inheritance, modification and redeclaration.
package Ch07
  partial model Base
    parameter Real k = 1;
    Real x(start = 1, fixed = true);
  end Base;

  model Extends "extends with a modifier"
    extends Base(k = 3);
  equation
    der(x) = -k * x;
  end Extends;

  model TwoBases "two base classes"
    extends Base;
    extends Offset(c = 2);
  equation
    der(x) = -k * x;
  end TwoBases;

  partial model Offset
    parameter Real c = 1;
    Real y = c + time;
  end Offset;

  model FinalModifier "a final modifier and a modification of a nested component"
    model Inner
      parameter Real a = 1;
      Real z = a * time;
    end Inner;
    Inner part(final a = 5);
  end FinalModifier;

  model Filter
    parameter Real T = 1;
    input Real u;
    output Real y(start = 0, fixed = true);
  equation
    T * der(y) = u - y;
  end Filter;

  model FastFilter
    extends Filter(T = 0.1);
  end FastFilter;

  model Redeclare "a replaceable component redeclared"
    replaceable Filter f constrainedby Filter;
  equation
    f.u = 1;
  end Redeclare;

  model UseRedeclare
    extends Redeclare(redeclare FastFilter f);
  end UseRedeclare;

  model ReplaceableClass "a replaceable class redeclared"
    replaceable model F = Filter;
    F f;
  equation
    f.u = 1;
  end ReplaceableClass;

  model UseReplaceableClass "a class redeclared in an extends modifier"
    extends ReplaceableClass(redeclare model F = FastFilter);
  end UseReplaceableClass;

  model FixedClass
    model F = Filter;
    F f;
  equation
    f.u = 1;
  end FixedClass;

  model RedeclareFixedClass "a class that is not replaceable redeclared in an extends modifier"
    extends FixedClass(redeclare model F = FastFilter); // invalid: has no replaceable class 'F'
  end RedeclareFixedClass;

  model RedeclareClassOnComponent "a class redeclared in a component modifier"
    ReplaceableClass r(redeclare model F = FastFilter);
  end RedeclareClassOnComponent;

  model ExtendsUnknown "extends a class nobody declared"
    extends Missing; // invalid: Missing
  end ExtendsUnknown;

  record Point
    Real px;
  end Point;

  model UseBadRecord "uses a record that extends a model"
    record BadRecord
      extends Filter; // invalid: cannot extend
    end BadRecord;
    BadRecord r;
  end UseBadRecord;

  model ModifyFinal "a final parameter cannot be modified again"
    model Inner
      final parameter Real a = 1;
      Real z = a * time;
    end Inner;
    Inner part(a = 5); // invalid: declares final
  end ModifyFinal;

  model RedeclareNotReplaceable "redeclare of a component not declared replaceable"
    model Holder
      Filter f;
    equation
      f.u = 1;
    end Holder;
    Holder h(redeclare FastFilter f); // invalid: replaceable
  end RedeclareNotReplaceable;

  model UnknownModifier "a modifier for a parameter that does not exist"
    extends Base(kk = 2); // invalid: kk
  equation
    der(x) = -k * x;
  end UnknownModifier;
end Ch07;
