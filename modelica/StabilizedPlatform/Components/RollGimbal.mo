within StabilizedPlatform.Components;
model RollGimbal "Gimbal rotating about the x axis of its parent (outer, roll gimbal)"
  extends PartialGimbalLink;
equation
  C11 = 1;
  C12 = 0;
  C13 = 0;
  C21 = 0;
  C22 = cg;
  C23 = sg;
  C31 = 0;
  C32 = -sg;
  C33 = cg;
  w[1] = wp[1] + gd;
  w[2] = wp[2];
  w[3] = wp[3];
  // c = -gd e x (C w_p), e = unit vector along axis 1
  c[1] = 0;
  c[2] = gd*wp[3];
  c[3] = -gd*wp[2];
  dw[1] = a_in[1] + gdd;
  dw[2] = a_in[2];
  dw[3] = a_in[3];
  Ke[1] = K11;
  Ke[2] = K12;
  Ke[3] = K13;
  Kee = K11;
  gdd = (flange.tau - s[1])/Kee;
  pa[1] = sc[1] + Ke[1]*(flange.tau - sc[1])/Kee;
  pa[2] = sc[2] + Ke[2]*(flange.tau - sc[1])/Kee;
  pa[3] = sc[3] + Ke[3]*(flange.tau - sc[1])/Kee;
end RollGimbal;
