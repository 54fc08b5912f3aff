"""Bad input raises the right exception type with the CLI's message; the interpreter survives."""

import numpy as np
import pytest

import voronet


def test_side_and_threads_messages_equal_the_cli(cli):
    for side in (-1.0, 0.0, float("inf")):
        msg = cli.error("tessellate", "--seeds", 10, "--side", side)
        with pytest.raises(ValueError) as e:
            voronet.tessellate(np.zeros((1, 3)), side)
        assert str(e.value) == msg
    msg = cli.error("tessellate", "--seeds", 10, "--threads", 0)
    with pytest.raises(ValueError) as e:
        voronet.tessellate(voronet.poisson(10), threads=0)
    assert str(e.value) == msg
    msg = cli.error("tessellate", "--seeds", 0)
    with pytest.raises(ValueError) as e:
        voronet.poisson(0)
    assert str(e.value) == msg


def test_seed_problems_raise_value_error_with_the_library_message():
    # The checks of Domain::validate, which the CLI runs on its seeds too.
    with pytest.raises(ValueError, match=r"^invalid input: duplicate seeds 0 and 2 at \(0.5, 0.5, 0.5\)$"):
        voronet.tessellate([[0.5, 0.5, 0.5], [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]])
    with pytest.raises(ValueError, match=r"^invalid input: seed 1 has coordinate y = 2, outside the box \[0, 1\]$"):
        voronet.tessellate([[0.5, 0.5, 0.5], [0.1, 2.0, 0.3]])
    with pytest.raises(ValueError, match=r"periodic boxes are half-open"):
        voronet.tessellate([[0.5, 0.5, 0.5], [1.0, 0.2, 0.3]], periodic=True)
    with pytest.raises(ValueError, match=r"coordinate z = NaN"):
        voronet.tessellate([[0.5, 0.5, np.nan]])
    with pytest.raises(ValueError, match=r"^invalid input: no seeds"):
        voronet.tessellate(np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"expected \(n, 3\)"):
        voronet.tessellate(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"^invalid parameter `box`"):
        voronet.tessellate([[0.5, 0.5, 0.5]], ((0, 0, 0), (1, -1, 1)))


def test_void_and_volume_messages_equal_the_cli(cli):
    msg = cli.error("voids", "--ratio", 2, "--kiang-d", 100)
    with pytest.raises(ValueError) as e:
        voronet.void_probabilities(2.0, kiang_d=100.0)
    assert str(e.value) == msg
    msg = cli.error("volumes", "--seeds", 100, "--nbin", 1)
    with pytest.raises(ValueError) as e:
        voronet.volume_statistics(np.ones(100), nbin=1)
    assert str(e.value) == msg


def test_missing_and_malformed_files(cli, tmp_path):
    missing = tmp_path / "missing.txt"
    msg = cli.error("catalog", "info", missing, "--format", "csv")
    with pytest.raises(OSError) as e:
        voronet.read_catalog(missing, "csv")
    assert str(e.value) == msg
    bad = tmp_path / "bad.csv"
    bad.write_text("ra,dec,z\n10,20,0.1\n10,abc,0.2\n")
    msg = cli.error("catalog", "info", bad, "--format", "csv")
    with pytest.raises(ValueError) as e:
        voronet.read_catalog(bad, "csv")
    assert str(e.value) == msg
    msg = cli.error("catalog", "info", bad, "--format", "nope")
    with pytest.raises(ValueError) as e:
        voronet.read_catalog(bad, "nope")
    assert str(e.value) == msg


def test_pair_count_errors():
    p = np.random.default_rng(1).uniform(0, 10, size=(3, 100))
    with pytest.raises(ValueError, match=r"^invalid parameter `rmax`"):
        voronet.DD(1, 1, np.linspace(0, 6, 4), *p, periodic=True, boxsize=10.0)
    with pytest.raises(ValueError, match=r"must lie in the periodic box"):
        voronet.DD(1, 1, np.linspace(0, 4, 4), *(p + 5), periodic=True, boxsize=10.0)
    with pytest.raises(ValueError, match=r"edge 2 is not larger than edge 1"):
        voronet.DD(1, 1, [0.0, 1.0, 1.0], *p, periodic=False)
    with pytest.raises(ValueError, match=r"needs boxsize"):
        voronet.DD(1, 1, [0.0, 1.0], *p)
    with pytest.raises(ValueError, match=r"weights for 100 points"):
        voronet.DD(1, 1, [0.0, 1.0], *p, weights1=np.ones(3), periodic=False)


def test_sections_need_faces_and_valid_radii():
    t = voronet.tessellate(voronet.poisson(300, seed=2))
    with pytest.raises(ValueError, match=r"faces=False"):
        voronet.plane(voronet.tessellate(voronet.poisson(300, seed=2), faces=False), 0.5)
    with pytest.raises(ValueError):
        voronet.sphere(t, 5.0)  # beyond the box
    with pytest.raises(ValueError):
        voronet.slice(t, alpha=3.0, width=75.0, r_min=0.3, r_max=0.1)
    # After all these errors the interpreter and the module still work.
    assert abs(voronet.plane(t, 0.5)["total_area"] - 1.0) < 1e-12
