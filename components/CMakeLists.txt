# Component plugins shipped with compage.
