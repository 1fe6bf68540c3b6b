// Specification chapter 9: connectors and connections.
package Ch09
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

  model Capacitor
    parameter Real C = 1;
    Pin p;
    Pin n;
    Real v(start = 1, fixed = true);
  equation
    v = p.v - n.v;
    C * der(v) = p.i;
    p.i + n.i = 0;
  end Capacitor;

  model Ground
    Pin p;
  equation
    p.v = 0;
  end Ground;

  model RC "connect(): potentials equal, flows sum to zero"
    Resistor r(R = 2);
    Capacitor c(C = 0.5);
    Ground g;
  equation
    connect(c.p, r.p);
    connect(r.n, c.n);
    connect(c.n, g.p);
  end RC;

  connector RealInput = input Real;
  connector RealOutput = output Real;

  block Integrator
    RealInput u;
    RealOutput y(start = 0, fixed = true);
  equation
    der(y) = u;
  end Integrator;

  model Causal "causal connectors: output to input"
    Integrator a;
    Integrator b;
  equation
    a.u = 1;
    connect(a.y, b.u);
  end Causal;

  model TwoSources "two outputs connected together"
    Integrator a;
    Integrator b;
  equation
    a.u = 1;
    b.u = 1;
    connect(a.y, b.y); // invalid: connect
  end TwoSources;

  model NotAConnector "connect() of a plain variable"
    Real x;
    Real y;
  equation
    x = time;
    connect(x, y); // invalid: not a connector
  end NotAConnector;

  connector Flange
    Real phi;
    flow Real tau;
  end Flange;

  model Mismatch "a pin connected to a flange"
    Pin p;
    Flange f;
  equation
    connect(p, f); // invalid: connect
    p.v = time;
  end Mismatch;

  record Position
    Real x;
    Real y;
  end Position;

  connector Frame
    Position p;
    flow Real f;
  end Frame;

  model RecordConnector "a record inside a connector"
    Frame a;
    Frame b;
  equation
    connect(a, b);
    a.p = Position(time, 2 * time);
    a.f = 1;
  end RecordConnector;
  model ArrayConnector "a connector with array members, three on one node"
    connector Bus
      Real v[2];
      flow Real i[2];
    end Bus;
    model Load
      parameter Real r = 1;
      Bus b;
    equation
      b.v = r * b.i;
    end Load;
    model Drive
      Bus b;
    equation
      b.v = {time, 2 * time};
    end Drive;
    Drive d;
    Load l1(r = 1), l2(r = 2);
  equation
    connect(d.b, l1.b);
    connect(d.b, l2.b);
  end ArrayConnector;
end Ch09;
