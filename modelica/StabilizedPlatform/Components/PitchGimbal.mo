within StabilizedPlatform.Components;
model PitchGimbal "Gimbal rotating about the y axis of its parent (middle, pitch gimbal)"
  extends PartialGimbalLink;
equation
  C11 = cg;
  C12 = 0;
  C13 = -sg;
  C21 = 0;
  C22 = 1;
  C23 = 0;
  C31 = sg;
  C32 = 0;
  C33 = cg;
  w[1] = wp[1];
  w[2] = wp[2] + gd;
  w[3] = wp[3];
  // c = -gd e x (C w_p), e = unit vector along axis 2
  c[1] = -gd*wp[3];
  c[2] = 0;
  c[3] = gd*wp[1];
  dw[1] = a_in[1];
  dw[2] = a_in[2] + gdd;
  dw[3] = a_in[3];
  Ke[1] = K12;
  Ke[2] = K22;
  Ke[3] = K23;
  Kee = K22;
  gdd = (flange.tau - s[2])/Kee;
  pa[1] = sc[1] + Ke[1]*(flange.tau - sc[2])/Kee;
  pa[2] = sc[2] + Ke[2]*(flange.tau - sc[2])/Kee;
  pa[3] = sc[3] + Ke[3]*(flange.tau - sc[2])/Kee;
end PitchGimbal;
