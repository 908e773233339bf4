//! Helpers shared by the integration tests (`crate::common::scene`, `crate::common::rrd`, ...).
#![allow(dead_code)]

pub mod bin;
pub mod http;
pub mod results;
pub mod rrd;
pub mod scene;
pub mod slurm;
