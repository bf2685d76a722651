%YAML:1.0
# BlueROV2 camera of the AIE-ORB-SLAM paper (its eqs. 11-12), ORB-SLAM3 v1.0 style.
File.version: "1.0"
Camera.type: "PinHole"
Camera1.fx: 615.370616
Camera1.fy: 614.814093
Camera1.cx: 317.848201
Camera1.cy: 239.591827
Camera1.k1: -0.286117
Camera1.k2: 0.179157
Camera1.p1: -0.001363
Camera1.p2: 0.001407
Camera1.k3: 0.0
Camera.width: 640
Camera.height: 480
Camera.fps: 20
Camera.RGB: 1
# ORB extractor, as in an ORB-SLAM3 settings file (a mission's slam {} overrides).
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
