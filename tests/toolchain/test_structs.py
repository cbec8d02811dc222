"""The C API's structs as tinydsm/toolchain/structs.py lays them out are the compiler's: every struct
of csrc/include/tinydsm.h and tinydsm_test.h, its size and each field's offset, against the host build (cffi)."""

from __future__ import annotations

import pytest

from tinydsm.model.sas import COMMAND_BYTES, POSE_PACKET_BYTES, SCALAR_PACKET_BYTES
from tinydsm.toolchain.structs import c_struct, c_structs, pack, unpack


@pytest.mark.parametrize("name", sorted(c_structs()))
def test_every_struct_has_the_compilers_layout(native, name):
    s = c_structs()[name]
    ffi = native.ffi
    host = dict(ffi.typeof(name).fields)
    if any(host[f.name].type.kind in ("pointer", "function") for f in s.fields):  # a struct of host pointers (dsm_io) has the host's sizes; only its field order is checked
        assert list(host) == [f.name for f in s.fields]
        return
    assert s.size == ffi.sizeof(name)
    for f in s.fields:
        assert f.offset == ffi.offsetof(name, f.name), (name, f.name)


def test_the_models_packet_and_command_sizes_are_the_headers():
    """What the config's mailbox bound (config.robot) charges for each packet and command."""
    assert (c_struct("dsm_pose").size, c_struct("dsm_scalar").size, c_struct("dsm_command").size) == \
           (POSE_PACKET_BYTES, SCALAR_PACKET_BYTES, COMMAND_BYTES)


def test_pack_and_unpack_are_inverse_and_refuse_unknown_fields():
    info = pack("dsm_step_info", step=7, selected=-1, n_events=2, events=[{"code": 3, "skill": 9}])
    v = unpack("dsm_step_info", info)
    assert (v["step"], v["selected"], v["n_events"], v["events"][0]) == (7, -1, 2,
                                                                       {"code": 3, "reserved": 0, "skill": 9})
    assert pack("dsm_step_info", v) == info
    with pytest.raises(KeyError):
        pack("dsm_pose", z=1)
