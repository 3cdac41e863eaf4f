"""The committed SDP policies share one copy of the encoder they were trained on."""

import json
from pathlib import Path

import pytest

from drake_tactile.checksums import sha256_file

MODELS = Path(__file__).resolve().parent.parent / "models"
TRAINED_ON = "e58d022b9f13853f17905fea0b4e1cd81447b618349c22904cf3decede27ca02"
"""SHA-256 of the encoder weights that the committed SDPs were trained with (frozen)."""


@pytest.mark.parametrize("policy", ["policies/sdp", "seed1/sdp"])
def test_committed_sdp_reads_the_encoder_it_was_trained_on(policy):
    directory = MODELS / policy
    encoder = directory / json.loads((directory / "policy.json").read_text())["encoder"]
    assert encoder.resolve() == (MODELS / "encoder" / "station").resolve()
    # A retrained station encoder would change SDP's input silently: it needs its own copy then.
    assert sha256_file(encoder / "model.safetensors") == TRAINED_ON, (
        f"{encoder} is not the encoder {policy} was trained on; copy that one into {directory}/encoder"
    )
