"""Channel stage: scenes, ray tracers, UAV kinematics, link budget and SRS emulation."""
