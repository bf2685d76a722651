%YAML:1.0
#--
#-----PinHole"
----Pin---PinHole"
'----PinHole"
Camera1.fx: 457.654
CameraU1.fy: 0
Camera1.p1:Camera1.fx: 457.65ÿÿÿÿÿÿÿÿÿÿÿÿÿÿ4
Cam.rU1eafy: 0
Camera1.p1:arcr.nFea15.4690
