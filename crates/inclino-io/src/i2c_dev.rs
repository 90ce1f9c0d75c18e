//! Linux i2c-dev: the MPU6050 on a Raspberry Pi's `/dev/i2c-1` (or any bus the kernel exposes).
use inclino_mpu6050::Mpu6050;

pub use linux_embedded_hal::I2cdev;

/// The MPU6050 at 0x68 on the i2c-dev bus at `path`; the error says how to enable the bus.
pub fn open_mpu6050(path: &str) -> Result<Mpu6050<I2cdev>, String> {
    let dev = I2cdev::new(path).map_err(|e| {
        format!("cannot open {path}: {e} (enable I2C with raspi-config, check the path)")
    })?;
    Ok(Mpu6050::new(dev))
}
