// Shared helpers of the integration tests (each test file includes this with `mod common;`).
#![allow(dead_code)]

use burn::tensor::Device;

/// The default CPU device of this build: burn-ndarray (feature `ndarray`), else flex.
#[allow(deprecated, unreachable_code)]
pub fn device() -> Device {
    #[cfg(feature = "ndarray")]
    return Device::ndarray();
    #[cfg(all(feature = "flex", not(feature = "ndarray")))]
    return Device::flex();
    Device::default()
}
