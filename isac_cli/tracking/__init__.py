"""The xApp tracker: measurement models, bistatic EKF, association, track management,
coast-bridging and the offline (ideal-channel) harness (paper Sec. Bistatic EKF Tracker)."""
