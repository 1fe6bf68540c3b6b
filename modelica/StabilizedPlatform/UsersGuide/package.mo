within StabilizedPlatform;
package UsersGuide "User's Guide: conventions, noise inputs, parameter sources"
  annotation(Documentation(info="<html><p>The User's Guide is kept as Markdown in
<code>docs/modelica/UsersGuide.md</code> (conventions, axes and signs, how noise inputs are scaled
with the step size, where every default parameter value comes from). One page per system:
<code>docs/modelica/PitchAxis.md</code>, <code>ThreeAxisPlatform.md</code>,
<code>AircraftDisturbance.md</code>.</p></html>"));
end UsersGuide;
