"""The RIC's admission challenge (isac_cli.live.admission): HMAC answers and the secret's pipe."""

import os

import pytest

from isac_cli.live import admission


def test_answer_verifies_only_for_the_same_secret_role_and_nonce():
    secret = admission.new_secret()
    payload, nonce = admission.challenge()
    good = admission.answer(secret, "node", payload)
    assert admission.verify(secret, "node", nonce, good)
    assert not admission.verify(secret, "xapp", nonce, good)  # an xApp's answer is not a node's
    assert not admission.verify(admission.new_secret(), "node", nonce, good)
    _, other_nonce = admission.challenge()
    assert not admission.verify(secret, "node", other_nonce, good)  # no replay onto a new challenge
    assert not admission.verify(secret, "node", nonce, good[:-1])


def test_answer_refuses_what_is_not_a_challenge():
    secret = admission.new_secret()
    with pytest.raises(ValueError, match="not an admission challenge"):
        admission.answer(secret, "node", b"\x00\x01E2AP")
    with pytest.raises(ValueError, match="unknown role"):
        admission.answer(secret, "dashboard", admission.challenge()[0])


def test_secret_travels_through_a_pipe_read_once():
    secret = admission.new_secret()
    fd = admission.hand_over(secret)
    assert admission.read_secret({"secret_fd": fd}) == secret
    with pytest.raises(OSError):
        os.fstat(fd)  # closed after the read
    assert admission.read_secret({}) is None
    r, w = os.pipe()
    os.write(w, b"short")
    os.close(w)
    with pytest.raises(ValueError, match="5 bytes"):
        admission.read_secret({"secret_fd": r})
