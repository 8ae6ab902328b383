//! The burn device of each backend a suite can name, and the cargo feature that brings
//! those left out of the build.

use anyhow::{Result, bail};
use burn::tensor::Device;

/// The device for a backend name.
pub fn device_for(backend: &str) -> Result<Device> {
    match backend {
        "flex" => Ok(Device::flex()),
        #[allow(deprecated)]
        "ndarray" => Ok(Device::ndarray()),
        #[cfg(feature = "cuda")]
        "cuda" => Ok(Device::cuda(0)),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
        #[cfg(feature = "tch")]
        #[allow(deprecated)]
        "tch" => Ok(Device::libtorch()),
        #[cfg(not(feature = "cuda"))]
        "cuda" => bail!("backend \"cuda\" needs locbench built with the cargo feature \"cuda\""),
        #[cfg(not(feature = "wgpu"))]
        "wgpu" => bail!("backend \"wgpu\" needs locbench built with the cargo feature \"wgpu\""),
        #[cfg(not(feature = "tch"))]
        "tch" => bail!("backend \"tch\" needs locbench built with the cargo feature \"tch\""),
        other => bail!("unknown backend {other:?} (flex, ndarray, tch, cuda, wgpu)"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_backend_left_out_of_the_build_names_the_cargo_feature_that_brings_it() {
        let built = [
            ("tch", cfg!(feature = "tch")),
            ("cuda", cfg!(feature = "cuda")),
            ("wgpu", cfg!(feature = "wgpu")),
        ];
        for (backend, _) in built.into_iter().filter(|(_, built)| !built) {
            assert_eq!(
                device_for(backend).unwrap_err().to_string(),
                format!(
                    "backend \"{backend}\" needs locbench built with the cargo feature \"{backend}\""
                )
            );
        }
        let e = device_for("torch").unwrap_err().to_string();
        assert!(
            e.contains("\"torch\"") && e.contains("flex, ndarray, tch, cuda, wgpu"),
            "{e}"
        );
        assert!(device_for("flex").is_ok());
    }
}
