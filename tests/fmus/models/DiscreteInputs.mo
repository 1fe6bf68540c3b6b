package DiscreteInputs "Integer and Boolean inputs, driven by tests/fmus/test_discrete_inputs.py"
  model Switch
    input Boolean b;
    input Integer k(start = 2);
    Real x(start = 0, fixed = true);
    Integer n(start = 0, fixed = true) "rising edges of b";
    Integer changes(start = 0, fixed = true) "changes of k";
    output Real y;
    output Integer last "k before its last change";
  equation
    der(x) = if b then k else -k;
    y = if b then 2 * x else x;
    when edge(b) then
      n = pre(n) + 1;
    end when;
    when change(k) then
      changes = pre(changes) + 1;
      last = pre(k);
    end when;
  end Switch;

  model Toggle "feeds Switch.b through the co-simulation master"
    output Boolean on;
  equation
    on = time >= 0.27 and time < 0.52;
  end Toggle;

  model DerOfInteger
    input Integer k;
    Real x(start = 0, fixed = true);
  equation
    der(x) = der(k);
  end DerOfInteger;
end DiscreteInputs;
