import os

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # never open a window if pygame is present

import tss_gym  # noqa: E402  (registers the IDs)

ENV_IDS = list(tss_gym.ENV_IDS)


@pytest.fixture(params=ENV_IDS)
def env_id(request):
    return request.param
