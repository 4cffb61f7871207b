pub mod planar_1dof;
