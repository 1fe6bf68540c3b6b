// Specification chapter 9: an array of components connected in a for-loop.
model Ladder "r[k].n in connect(): the parser only takes a subscript on the last name"
  connector Pin
    Real v;
    flow Real i;
  end Pin;
  model Resistor
    parameter Real R = 1;
    Pin p;
    Pin n;
  equation
    p.v - n.v = R * p.i;
    p.i + n.i = 0;
  end Resistor;
  parameter Integer n = 3;
  Resistor r[n](each R = 1);
  Pin a;
  Pin b;
equation
  a.v = time;
  b.v = 0;
  connect(a, r[1].p);
  for k in 1:n - 1 loop
    connect(r[k].n, r[k + 1].p);
  end for;
  connect(r[n].n, b);
end Ladder;
