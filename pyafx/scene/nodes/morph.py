"""MorphShape (AFX Amd 1, 4.3.6): a base shape plus weighted targets.

``SFShapeNode`` admits Shape and (pyafx decision, docs/decisions.md) MorphShape,
so morphs can nest.
"""

from pyafx.scene.node import declare

TABLE = """
NODE MorphShape : SF3DNode SF2DNode SFShapeNode
  exposedField SFInt32     morphID          0            [0,1023]
  exposedField SFShapeNode baseShape        NULL
  exposedField MFShapeNode targetShapes     []
  exposedField MFFloat     weights          []
"""

declare(TABLE, family="morph")
