"""The xApp tracker (paper Sec. Bistatic EKF Tracker), one module per role (Stone Soup layout).

* :mod:`.models` - bistatic measurement models per pair and their inversion
* :mod:`.ekf` - the bistatic EKF and the CV predictor (:class:`~.ekf.Predictor`)
* :mod:`.types` - :class:`~.types.Track`, :class:`~.types.PairMeasurements`, the track row
* :mod:`.initiator` - :class:`~.initiator.Initiator`: measurement-inversion initiation
* :mod:`.associator` - :class:`~.associator.Associator`: gated Hungarian assignment;
  :class:`~.associator.Clusterer`: intra-CPI clustering
* :mod:`.updater` - :class:`~.updater.Updater`: EKF update with the pair's model
* :mod:`.deleter` - :class:`~.deleter.Deleter`: coast limit, failed M-of-N
* :mod:`.manager` - :class:`~.manager.TrackManager`: confirmation, deletion, merging, identifiers
* :mod:`.bridging` - :class:`~.bridging.Bridger`: time-driven coast-bridging
* :mod:`.xapp` - :class:`~.xapp.Tracker` composing them; :func:`~.xapp.track_detections`
* :mod:`.harness` - the offline (ideal-channel) harness
"""
