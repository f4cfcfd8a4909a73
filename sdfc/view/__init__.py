"""Live view of a scene file: ``sdfc view`` (a local server that follows the
file as it is saved, with a panel of its parameters) and the notebook
display of a ``Scene`` (``_repr_png_``, ``_repr_html_``, ``show``)."""
