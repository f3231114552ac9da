"""What a live session records per pose: one plain row, shared by live and storage.

A :class:`FrameRecord` is written for every pose the engine stepped through,
including poses that were coalesced and got no frame of their own
(``replied`` false), so a recording holds the whole tracked motion and
replaying its poses through a :class:`~server.live.LiveSession` reproduces
every frame. Values are the wire (Unity) values, exactly what the headset
sent and received, so a recording can be compared with a client log without
converting anything.

This module is plain Python on purpose: :mod:`server.live` produces records
without knowing about a database, and :mod:`server.storage` stores them
without knowing about the engine.

A record is a :class:`~typing.NamedTuple` because one is built for every
pose a server steps: recording a pose costs one tuple, and the storage packs
a batch of them column by column (``zip(*records)``, see
:mod:`server.storage.chunks`) without a conversion per record. Like any
tuple it is immutable and compares by value, also with a plain tuple of the
same values.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from protocol.messages import FrameMessage, Gains, PoseMessage, ResetStatus, UnityPose

__all__ = ["FRAME_RECORD_FIELDS", "FrameRecord"]


class FrameRecord(NamedTuple):
    """One stepped pose and the frame computed for it, in wire units.

    Built by :meth:`of`, by keyword, or positionally (``FrameRecord(*values)``,
    as the live session and the storage do).

    >>> r = FrameRecord("s", 7, 0.1, 1.7e9, 1.0, 2.0, 90.0, 0.0, 0.0, 0.0, 1.0, 2.0, 90.0,
    ...                 1.0, 1.0, 0.0, 0.0, "none", None, None, None, 0.2, True)
    >>> r.seq, r.pose().yaw, r.as_row()["replied"], len(r) == len(FRAME_RECORD_FIELDS)
    (7, 90.0, True, True)
    """

    session_id: str
    seq: int
    #: Client time of the pose (seconds, the headset's clock).
    t: float
    #: Server wall-clock time the pose was received (Unix seconds).
    received_at: float
    pose_x: float
    pose_z: float
    pose_yaw: float
    rig_x: float
    rig_z: float
    rig_yaw: float
    virtual_x: float
    virtual_z: float
    virtual_yaw: float
    #: Gains as on the wire: physical/virtual ratios; curvature in deg/m.
    translation: float
    rotation: float
    curvature: float
    alignment: float
    reset_state: str
    reset_target_yaw: float | None
    reset_direction: str | None
    reset_progress: float | None
    server_ms: float
    #: True when a frame was sent for this pose; false when it was coalesced.
    replied: bool

    @classmethod
    def of(
        cls,
        session_id: str,
        pose: PoseMessage,
        frame: FrameMessage,
        *,
        received_at: float,
        replied: bool,
    ) -> FrameRecord:
        """The record of ``pose`` and the ``frame`` computed for it."""
        rig = frame.rig
        virtual = frame.virtual
        gains = frame.gains
        reset = frame.reset
        # tuple.__new__ with the values in field order: what the generated
        # keyword __new__ ends up doing, without the call's argument binding.
        return _new_tuple(
            cls,
            (
                session_id,
                pose.seq,
                pose.t,
                received_at,
                pose.x,
                pose.z,
                pose.yaw,
                rig.x,
                rig.z,
                rig.yaw,
                virtual.x,
                virtual.z,
                virtual.yaw,
                gains.translation,
                gains.rotation,
                gains.curvature,
                frame.alignment,
                reset.state,
                reset.target_yaw,
                reset.direction,
                reset.progress,
                frame.server_ms,
                replied,
            ),
        )

    def pose(self) -> PoseMessage:
        """The pose as the headset sent it (to replay a recording)."""
        return PoseMessage(seq=self.seq, t=self.t, x=self.pose_x, z=self.pose_z, yaw=self.pose_yaw)

    def frame(self) -> FrameMessage:
        """The frame computed for the pose (the one sent, when ``replied``)."""
        return FrameMessage.model_validate(
            {
                "seq": self.seq,
                "rig": UnityPose(x=self.rig_x, z=self.rig_z, yaw=self.rig_yaw),
                "virtual": UnityPose(x=self.virtual_x, z=self.virtual_z, yaw=self.virtual_yaw),
                "gains": Gains(
                    translation=self.translation, rotation=self.rotation, curvature=self.curvature
                ),
                "alignment": self.alignment,
                "reset": ResetStatus.model_validate(
                    {
                        "state": self.reset_state,
                        "target_yaw": self.reset_target_yaw,
                        "direction": self.reset_direction,
                        "progress": self.reset_progress,
                    }
                ),
                "server_ms": self.server_ms,
            }
        )

    def as_row(self) -> dict[str, Any]:
        """Column name to value, for a bulk insert or a JSON line."""
        return dict(zip(FRAME_RECORD_FIELDS, self, strict=True))


_new_tuple = tuple.__new__

#: Field names in order: the stored fields of a frame row and the columns of the CSV export.
FRAME_RECORD_FIELDS: tuple[str, ...] = FrameRecord._fields
