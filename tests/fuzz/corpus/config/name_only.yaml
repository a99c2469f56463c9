component: widget
--set component.params.offset=-7
--set extra.list=[1, 2]
