"""Grouping, bindable, light, sensor and interpolator nodes (VRML97 / MPEG-4 BIFS)."""

from pyafx.scene.node import declare

_GROUP = """
  eventIn      MF3DNode    addChildren
  eventIn      MF3DNode    removeChildren
  exposedField MF3DNode    children         []
  field        SFVec3f     bboxCenter       0 0 0
  field        SFVec3f     bboxSize         -1 -1 -1
"""

_INTERP = """
  eventIn      SFFloat     set_fraction
  exposedField MFFloat     key              []
  exposedField {mf}        keyValue         []
  eventOut     {out}       value_changed
"""

TABLE = (
    "NODE Group : SF3DNode" + _GROUP
    + "NODE OrderedGroup : SF3DNode" + _GROUP + """
  exposedField MFFloat     order            []
"""
    + "NODE Transform : SF3DNode" + _GROUP + """
  exposedField SFVec3f     center           0 0 0
  exposedField SFRotation  rotation         0 0 1 0
  exposedField SFVec3f     scale            1 1 1        (0,+I)
  exposedField SFRotation  scaleOrientation 0 0 1 0
  exposedField SFVec3f     translation      0 0 0

NODE Viewpoint : SF3DNode SFViewpointNode
  eventIn      SFBool      set_bind
  exposedField SFFloat     fieldOfView      0.785398     (0,3.1415927)
  exposedField SFBool      jump             TRUE
  exposedField SFRotation  orientation      0 0 1 0
  exposedField SFVec3f     position         0 0 10
  field        SFString    description      ""
  exposedField SFVec3f     centerOfRotation 0 0 0
  eventOut     SFTime      bindTime
  eventOut     SFBool      isBound

NODE NavigationInfo : SF3DNode SFNavigationInfoNode
  eventIn      SFBool      set_bind
  exposedField MFFloat     avatarSize       [0.25 1.6 0.75]  [0,+I]
  exposedField SFBool      headlight        TRUE
  exposedField SFFloat     speed            1            [0,+I]
  exposedField MFString    type             ["WALK" "ANY"]
  exposedField MFString    transitionType   ["LINEAR"]
  exposedField SFFloat     visibilityLimit  0            [0,+I]
  eventOut     SFBool      isBound

NODE Background : SF3DNode SFBackground3DNode
  eventIn      SFBool      set_bind
  exposedField MFFloat     groundAngle      []           [0,1.5707964]
  exposedField MFColor     groundColor      []           [0,1]
  exposedField MFString    backUrl          []
  exposedField MFString    bottomUrl        []
  exposedField MFString    frontUrl         []
  exposedField MFString    leftUrl          []
  exposedField MFString    rightUrl         []
  exposedField MFString    topUrl           []
  exposedField MFFloat     skyAngle         []           [0,3.1415927]
  exposedField MFColor     skyColor         [0 0 0]      [0,1]
  eventOut     SFBool      isBound

NODE WorldInfo : SF3DNode SF2DNode
  field        MFString    info             []
  field        SFString    title            ""

NODE DirectionalLight : SF3DNode
  exposedField SFFloat     ambientIntensity 0            [0,1]
  exposedField SFColor     color            1 1 1        [0,1]
  exposedField SFVec3f     direction        0 0 -1
  exposedField SFFloat     intensity        1            [0,1]
  exposedField SFBool      on               TRUE
  exposedField SFBool      global           FALSE

NODE PointLight : SF3DNode
  exposedField SFFloat     ambientIntensity 0            [0,1]
  exposedField SFVec3f     attenuation      1 0 0        [0,+I]
  exposedField SFColor     color            1 1 1        [0,1]
  exposedField SFFloat     intensity        1            [0,1]
  exposedField SFVec3f     location         0 0 0
  exposedField SFBool      on               TRUE
  exposedField SFFloat     radius           100          [0,+I]
  exposedField SFBool      global           TRUE

NODE SpotLight : SF3DNode
  exposedField SFFloat     ambientIntensity 0            [0,1]
  exposedField SFVec3f     attenuation      1 0 0        [0,+I]
  exposedField SFFloat     beamWidth        1.570796     (0,1.5707964]
  exposedField SFColor     color            1 1 1        [0,1]
  exposedField SFFloat     cutOffAngle      0.785398     (0,1.5707964]
  exposedField SFVec3f     direction        0 0 -1
  exposedField SFFloat     intensity        1            [0,1]
  exposedField SFVec3f     location         0 0 0
  exposedField SFBool      on               TRUE
  exposedField SFFloat     radius           100          [0,+I]
  exposedField SFBool      global           TRUE

NODE TimeSensor : SF3DNode SF2DNode SFTimeSensorNode
  exposedField SFTime      cycleInterval    1            (0,+I)
  exposedField SFBool      enabled          TRUE
  exposedField SFBool      loop             FALSE
  exposedField SFTime      startTime        0
  exposedField SFTime      stopTime         0
  exposedField SFTime      pauseTime        0
  exposedField SFTime      resumeTime       0
  eventOut     SFTime      cycleTime
  eventOut     SFFloat     fraction_changed
  eventOut     SFBool      isActive
  eventOut     SFTime      time
"""
    + "NODE ScalarInterpolator : SF3DNode SF2DNode" + _INTERP.format(mf="MFFloat", out="SFFloat")
    + "NODE PositionInterpolator : SF3DNode" + _INTERP.format(mf="MFVec3f", out="SFVec3f")
    + "NODE OrientationInterpolator : SF3DNode" + _INTERP.format(mf="MFRotation", out="SFRotation")
    + "NODE ColorInterpolator : SF3DNode SF2DNode" + _INTERP.format(mf="MFColor", out="SFColor")
    + "NODE CoordinateInterpolator : SF3DNode" + _INTERP.format(mf="MFVec3f", out="MFVec3f")
    + "NODE NormalInterpolator : SF3DNode" + _INTERP.format(mf="MFVec3f", out="MFVec3f")
)

declare(TABLE, family="core")
