# Helper libraries shared by plugins (not plugins): the paper's empirical relations (almansi,
# infinitesimal), finite-strain elasto-plasticity (mu_i, drucker_prager), the observers'
# free-surface fits and flow rates, and the drag laws' gas slip (a header, drag_common/).
add_subdirectory(empirical_relations)
add_subdirectory(elastoplastic)
add_subdirectory(observer_common)
