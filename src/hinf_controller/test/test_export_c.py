"""The C export refuses what it cannot reproduce exactly, naming why."""

from __future__ import annotations

from pathlib import Path

import pytest

from hinf_controller.design.export_c import ExportError, write_c
from hinf_controller.design_file import default_design_path, load_design


def test_the_default_design_is_refused_not_written_wrong(tmp_path: Path) -> None:
    with pytest.raises(ExportError, match=r"inputs \['i_ref', 'i_inv', 'v_pcc'\].*schedule"):
        write_c(load_design(default_design_path("hinf")), tmp_path)
    assert list(tmp_path.iterdir()) == []
