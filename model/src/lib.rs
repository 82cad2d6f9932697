pub mod rbd;
pub mod urdf;
