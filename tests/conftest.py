"""Shared test set-up. The helper modules beside this file (``plan_check``, ``limits_check``,
``scenes``, ``urdf_factory``) are importable from every test folder: ``pyproject.toml`` puts
``tests/`` on the path (``[tool.pytest.ini_options] pythonpath``)."""
