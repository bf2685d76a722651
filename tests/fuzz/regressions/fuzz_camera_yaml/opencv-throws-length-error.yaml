%YAML:1.0
#%w
Cam:


 3
era1.cx:


 Fx:ö

 :


 60xs:341a.h.%:YAM: 28
Camera.k3: 1.4
Camera.width: 639
Camera.height: 680
Camera.fps: 30.0
Camera1.fx: 0
atur: