"""The reach task: the definition (``task``), the demonstrator (``expert``), and what the
learning code calls to run either on a backend (``episodes``). Imports ``sim`` only."""
