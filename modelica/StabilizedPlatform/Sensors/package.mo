within StabilizedPlatform;
package Sensors "Accelerometer, rate gyro, gimbal encoder, POS attitude; noise enters as inputs"
end Sensors;
