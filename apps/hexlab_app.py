"""hexlab's app: explore poses, edit gaits, run evolutions, compare fitness strategies.

Launch from the repository root (so .streamlit/config.toml applies)::

    .venv/bin/streamlit run apps/hexlab_app.py
"""

import streamlit as st

# No page_icon: a Material icon as favicon is fetched from fonts.gstatic.com (the page must stay offline).
st.set_page_config(page_title="hexlab", layout="wide")

pages = [
    st.Page("pages/pose.py", title="Pose", icon=":material/accessibility_new:", default=True),
    st.Page("pages/gait.py", title="Gait", icon=":material/directions_walk:"),
    st.Page("pages/evolve.py", title="Evolve", icon=":material/timeline:"),
    st.Page("pages/compare.py", title="Compare", icon=":material/compare:"),
]
st.navigation(pages).run()
