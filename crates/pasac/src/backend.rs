//! Picking a burn device by name, for command lines and benches.

use burn::tensor::Device;

/// The backends compiled into this build, by the names [`device`] accepts, default first.
pub fn available() -> Vec<&'static str> {
    let mut names = Vec::new();
    if cfg!(feature = "ndarray") {
        names.push("ndarray");
    }
    if cfg!(feature = "flex") {
        names.push("flex");
    }
    if cfg!(feature = "wgpu") {
        names.push("wgpu");
    }
    if cfg!(feature = "cuda") {
        names.push("cuda");
    }
    names
}

/// The device of the named backend (`"ndarray"`, `"flex"`, `"wgpu"`, `"cuda"`; `"default"`
/// for the first of [`available`]), or `None` if that backend is not compiled in.
///
/// ```
/// let device = pasac::backend::device("default").expect("a CPU backend is enabled");
/// # let _ = device;
/// ```
#[allow(deprecated)] // `Device::ndarray` is deprecated in burn 0.22 in favour of flex
pub fn device(name: &str) -> Option<Device> {
    match name {
        "default" => available().first().and_then(|n| device(n)),
        #[cfg(feature = "ndarray")]
        "ndarray" => Some(Device::ndarray()),
        #[cfg(feature = "flex")]
        "flex" => Some(Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" => Some(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(feature = "cuda")]
        "cuda" => Some(Device::cuda(0)),
        _ => None,
    }
}
