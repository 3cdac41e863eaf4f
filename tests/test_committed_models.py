"""The committed SDP policies share one copy of the encoder they were trained on."""

import json
from pathlib import Path

import pytest

from drake_tactile.checksums import sha256_file

MODELS = Path(__file__).resolve().parent.parent / "models"
TRAINED_ON = "e58d022b9f13853f17905fea0b4e1cd81447b618349c22904cf3decede27ca02"
"""SHA-256 of the encoder weights that the committed SDPs were trained with (frozen)."""


GENERAL_TRAINED_ON = "e7341c42c12acd152838ed2735b1c17f17c0e22c2c976cf6eb7b27f83bdbd6d4"
"""SHA-256 of the general encoder's weights that sdp_gen was trained with (frozen)."""

GENERAL_LONG_TRAINED_ON = "87d79d2a89f1722c0772d5ad222c1f90eb01193696e250c81fded5a5fafbe611"
"""SHA-256 of the longer-trained general encoder's weights that sdp_gen_long was trained with (frozen)."""


@pytest.mark.parametrize(
    "policy, encoder_name, trained_on",
    [
        ("policies/sdp", "station", TRAINED_ON),
        ("seed1/sdp", "station", TRAINED_ON),
        ("policies/sdp_gen", "general", GENERAL_TRAINED_ON),
        ("seed1/sdp_gen", "general", GENERAL_TRAINED_ON),
        ("policies/sdp_gen_warm", "general", GENERAL_TRAINED_ON),
        ("policies/sdp_60k", "station", TRAINED_ON),
        ("policies/sdp_gen_touch", "general", GENERAL_TRAINED_ON),
        ("policies/sdp_gen_scaled", "general", GENERAL_TRAINED_ON),
        ("policies/sdp_gen_long", "general_long", GENERAL_LONG_TRAINED_ON),
        ("seed1/sdp_gen_long", "general_long", GENERAL_LONG_TRAINED_ON),
    ],
)
def test_committed_sdp_reads_the_encoder_it_was_trained_on(policy, encoder_name, trained_on):
    directory = MODELS / policy
    encoder = directory / json.loads((directory / "policy.json").read_text())["encoder"]
    assert encoder.resolve() == (MODELS / "encoder" / encoder_name).resolve()
    # A retrained encoder would change SDP's input silently: it needs its own copy then.
    assert sha256_file(encoder / "model.safetensors") == trained_on, (
        f"{encoder} is not the encoder {policy} was trained on; copy that one into {directory}/encoder"
    )
