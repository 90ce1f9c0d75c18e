//! MPU6050 register map (InvenSense RM-MPU-6000A-00 rev 4.2): the registers the driver uses.

/// Default I2C address (AD0 low); 0x69 with AD0 high.
pub const ADDRESS: u8 = 0x68;
/// Sample rate divider: output rate = gyro rate / (1 + SMPLRT_DIV).
pub const SMPLRT_DIV: u8 = 0x19;
/// DLPF (bits 2:0) and FSYNC configuration.
pub const CONFIG: u8 = 0x1A;
/// Gyro full scale (bits 4:3).
pub const GYRO_CONFIG: u8 = 0x1B;
/// Accelerometer full scale (bits 4:3).
pub const ACCEL_CONFIG: u8 = 0x1C;
/// First of the 14 data bytes: accel X/Y/Z, temperature, gyro X/Y/Z, big-endian i16.
pub const ACCEL_XOUT_H: u8 = 0x3B;
/// Power management 1: bit 6 SLEEP, bit 7 DEVICE_RESET, bits 2:0 clock source.
pub const PWR_MGMT_1: u8 = 0x6B;
/// WHO_AM_I: 0x68 on a genuine MPU6050.
pub const WHO_AM_I: u8 = 0x75;
/// The value a genuine part answers.
pub const WHO_AM_I_MPU6050: u8 = 0x68;
