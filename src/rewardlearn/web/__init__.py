"""The browser front end: a FastAPI app where a person answers queries (``rewardlearn serve``).

Needs the ``web`` extra (``pip install 'rewardlearn[web]'``); importing this package does not
import FastAPI until an app is created.
"""

from rewardlearn.web.app import MAX_BODY_BYTES, create_app, serve

__all__ = ["MAX_BODY_BYTES", "create_app", "serve"]
