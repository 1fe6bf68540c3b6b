within;
package StabilizedPlatform "Gyro-stabilized airborne camera platform: gimbals, torque motors, sensors and aircraft disturbances"
  annotation(Documentation(info="<html><p>Library of the parts of a three-gimbal airborne remote-sensing
stabilized platform (roll outer, pitch middle, azimuth inner), after the layout of the Modelica
Standard Library. Exportable systems live in <code>Systems</code>. Equations, parameters and
conventions: <code>docs/modelica/</code> and the <code>UsersGuide</code>.</p></html>"));
end StabilizedPlatform;
