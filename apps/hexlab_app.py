"""hexlab's app: explore poses, edit gaits, run evolutions, compare fitness strategies.

Launch from the repository root (so .streamlit/config.toml applies)::

    .venv/bin/streamlit run apps/hexlab_app.py
"""

import streamlit as st

# No page or page_icon icons: Streamlit fetches a Material icon used as favicon from fonts.gstatic.com,
# and the app must not reach the internet (tests/e2e checks every request).
st.set_page_config(page_title="hexlab", layout="wide")
import common  # noqa: E402  (after set_page_config)

common.admit()  # a class server (hexlab app --class): the join token and the session cap, before anything else

common.warm_up()  # once per server (a progress bar meanwhile): the model is ready before the first slider or Start
common.url_state()  # a reload keeps the gait and the robot (they are in the page's address)

pages = [
    st.Page("views/pose.py", title="Pose", default=True),
    st.Page("views/gait.py", title="Gait"),
    st.Page("views/evolve.py", title="Evolve"),
    st.Page("views/compare.py", title="Compare"),
    st.Page("views/design.py", title="Design"),
    st.Page("views/robot.py", title="Robot"),
    st.Page("views/illuminate.py", title="Illuminate"),
    st.Page("views/adapt.py", title="Adapt"),
]
# The page scripts live in views/, not pages/: a pages/ folder would also be picked up by Streamlit's
# older folder-based navigation, and opening e.g. /gait in a new tab would skip this script.
st.navigation(pages).run()
