import pytest

from stewart_pin.model.loading import load_model


@pytest.fixture(scope="session")
def sm():
    """The committed description, loaded once."""
    return load_model()
