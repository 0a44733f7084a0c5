"""The quantisation state both ways of the BIFS coding keep (14496-11 §8.8.3.1): the
active QuantizationParameter, the stack that a new one pushes the old onto, the global
QP, and the state of the coordinate-index category (14) that counts the coordinates.

The decoder (:class:`~pyafx.formats.bifs.decoder.BifsDecoder`) and the encoder
(:class:`~pyafx.formats.bifs.encoder.BifsEncoder`) must move through it identically, so
both inherit it from here.
"""

from __future__ import annotations

from pyafx.scene.node import Node


class QpState:
    """QP bookkeeping over ``qp``, ``qp_stack``, ``global_qp``, ``storing_coord``,
    ``coord_stored`` and ``num_coord``, attributes the coder sets up.

    Examples
    --------
    >>> s = QpState(); s.qp, s.qp_stack, s.global_qp = None, [], None
    >>> a, b = Node("QuantizationParameter"), Node("QuantizationParameter")
    >>> s._qp_set(a); s._qp_set(b); s._qp_remove(True); s.qp is a
    True
    """

    def _qp_set(self, qp: Node) -> None:
        if self.qp is not None and self.qp is not self.global_qp:
            self.qp_stack.insert(0, self.qp)
        self.qp = qp

    def _qp_remove(self, activate_previous: bool) -> None:
        self.qp = None
        if not activate_previous:
            return
        if self.qp_stack:
            self.qp = self.qp_stack.pop(0)
        elif self.global_qp is not None:
            self.qp = self.global_qp

    def _qp14_enter(self, enter: bool) -> None:
        if self.qp is None:
            return
        if enter:
            self.storing_coord = True
        else:
            if self.storing_coord:
                self.coord_stored = True
            self.storing_coord = False

    def _qp14_reset(self) -> None:
        self.coord_stored = self.storing_coord = False
        self.num_coord = 0

    def _qp14_length(self, n: int) -> None:
        if self.qp is None or not self.storing_coord or self.coord_stored:
            return
        self.num_coord = n
