"""The build-data pipeline (DESIGN §3.3), above ``routes/`` and ``instructions/``: per-scene route
construction + instruction generation/verification + sample selection (``build.py``), the
resumable many-scene dataset with its report (``dataset.py``) and the instruction rewrite of an
existing episode file (``rewrite.py``)."""
