within StabilizedPlatform.Components;
model AzimuthGimbal "Gimbal rotating about the z axis of its parent (inner, azimuth gimbal)"
  extends PartialGimbalLink;
equation
  C11 = cg;
  C12 = sg;
  C13 = 0;
  C21 = -sg;
  C22 = cg;
  C23 = 0;
  C31 = 0;
  C32 = 0;
  C33 = 1;
  w[1] = wp[1];
  w[2] = wp[2];
  w[3] = wp[3] + gd;
  // c = -gd e x (C w_p), e = unit vector along axis 3
  c[1] = gd*wp[2];
  c[2] = -gd*wp[1];
  c[3] = 0;
  dw[1] = a_in[1];
  dw[2] = a_in[2];
  dw[3] = a_in[3] + gdd;
  Ke[1] = K13;
  Ke[2] = K23;
  Ke[3] = K33;
  Kee = K33;
  gdd = (flange.tau - s[3])/Kee;
  pa[1] = sc[1] + Ke[1]*(flange.tau - sc[3])/Kee;
  pa[2] = sc[2] + Ke[2]*(flange.tau - sc[3])/Kee;
  pa[3] = sc[3] + Ke[3]*(flange.tau - sc[3])/Kee;
end AzimuthGimbal;
