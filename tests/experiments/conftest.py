"""One ``armtrack reproduce --quick --arms`` report shared by the reproduce tests (it takes
a while: every study of the pipeline runs, shortened, the other arms' section with it)."""

import pytest

from armtrack import cli


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "report"
    rc = cli.main(["reproduce", "--quick", "--arms", "--out", str(out), "--workers", "2"])
    assert rc == 0
    return out
