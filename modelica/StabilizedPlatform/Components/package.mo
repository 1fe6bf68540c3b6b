within StabilizedPlatform;
package Components "Mechanical and electrical parts: torque motor, transmission, friction, gimbal frames"
end Components;
